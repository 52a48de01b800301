# The executor process: DDS node around retarget_executor.
add_library(retarget_executor_node src/executor_node.cpp)
target_include_directories(retarget_executor_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(retarget_executor_node PUBLIC retarget_executor retarget_config retarget_dds)

add_executable(executor ../main.cpp)
target_link_libraries(executor PRIVATE retarget_executor_node CLI11::CLI11)
