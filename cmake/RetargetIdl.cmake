# RetargetIdl.cmake: generate Fast DDS topic types from IDL files at build time.
#
#   retarget_add_idl_library(<target> IDL <file.idl>...)
#
# For every IDL file <Name>.idl, runs fastddsgen 2.3 (${FASTDDSGEN_EXECUTABLE}, found by the
# top-level CMakeLists.txt) into ${CMAKE_CURRENT_BINARY_DIR}/generated, producing <Name>.h,
# <Name>.cxx, <Name>PubSubTypes.h and <Name>PubSubTypes.cxx, and compiles the .cxx files into
# one static library <target> linking fastrtps and fastcdr (PUBLIC: the generated headers
# include theirs). Consumers write `#include "<Name>.h"` and `#include "<Name>PubSubTypes.h"`.
#
# The pattern is PX4's msg/CMakeLists.txt: add_custom_command(OUTPUT ... DEPENDS <idl>
# <generator>), so the sources are regenerated only when the IDL or the generator changes,
# and generated code lives only in the build tree (never committed).
#
# Generated code is not ours: its sources are compiled with warnings off, and its include
# directory is a SYSTEM include so our -Wall -Wextra -Wpedantic -Wshadow stay quiet on it.

include_guard(GLOBAL)

function(retarget_add_idl_library target)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "IDL")
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "retarget_add_idl_library(${target}): unexpected arguments '${ARG_UNPARSED_ARGUMENTS}'")
  endif()
  if(NOT ARG_IDL)
    message(FATAL_ERROR "retarget_add_idl_library(${target}): no IDL files given (use IDL <file.idl>...)")
  endif()
  if(NOT FASTDDSGEN_EXECUTABLE)
    message(FATAL_ERROR "retarget_add_idl_library(${target}): FASTDDSGEN_EXECUTABLE is not set; "
                        "install Debian's fastddsgen (scripts/install-deps.sh) and re-run cmake")
  endif()

  set(output_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  file(MAKE_DIRECTORY ${output_dir})

  set(generated_sources "")
  set(generated_headers "")
  foreach(idl_file IN LISTS ARG_IDL)
    get_filename_component(idl_path ${idl_file} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    if(NOT EXISTS ${idl_path})
      message(FATAL_ERROR "retarget_add_idl_library(${target}): IDL file '${idl_path}' does not exist")
    endif()
    get_filename_component(idl_name ${idl_path} NAME_WE)
    set(outputs
      ${output_dir}/${idl_name}.h
      ${output_dir}/${idl_name}.cxx
      ${output_dir}/${idl_name}PubSubTypes.h
      ${output_dir}/${idl_name}PubSubTypes.cxx)
    add_custom_command(
      OUTPUT ${outputs}
      COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -d ${output_dir} ${idl_path}
      DEPENDS ${idl_path} ${FASTDDSGEN_EXECUTABLE}
      WORKING_DIRECTORY ${output_dir}
      COMMENT "fastddsgen: generating topic types from ${idl_name}.idl"
      VERBATIM)
    list(APPEND generated_sources ${output_dir}/${idl_name}.cxx ${output_dir}/${idl_name}PubSubTypes.cxx)
    list(APPEND generated_headers ${output_dir}/${idl_name}.h ${output_dir}/${idl_name}PubSubTypes.h)
  endforeach()

  set_source_files_properties(${generated_sources} PROPERTIES GENERATED TRUE COMPILE_OPTIONS "-w")
  set_source_files_properties(${generated_headers} PROPERTIES GENERATED TRUE HEADER_FILE_ONLY TRUE)

  add_library(${target} STATIC ${generated_sources} ${generated_headers})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} SYSTEM PUBLIC $<BUILD_INTERFACE:${output_dir}>)
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
endfunction()
