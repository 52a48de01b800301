# idl: the DDS topic types of the subsystem (module retarget::msg in Retarget.idl).
#
# Target retarget_idl: the fastddsgen-generated types and their TopicDataTypes, generated into
# this folder's build tree at build time (never committed). Code that links it writes
#   #include "Retarget.h"             // retarget::msg::RetargetRequest, TorqueSchedule, ...
#   #include "RetargetPubSubTypes.h"  // retarget::msg::RetargetRequestPubSubType, ...
# Built only without RETARGET_UNIT_ONLY (the top-level CMakeLists adds this folder then).

include(RetargetIdl)

retarget_add_idl_library(retarget_idl IDL Retarget.idl)
