cmake_minimum_required(VERSION 3.8)
project(jointdep_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(unique_identifier_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointSegmentation.msg"
  "msg/LockingObservation.msg"
  "msg/JointDependency.msg"
  "msg/DependencyBelief.msg"
  "msg/ExplorationAction.msg"
  "msg/GoalRefusal.msg"
  "msg/ExplorationProgress.msg"
  "msg/SegmentBorders.msg"
  "msg/Readiness.msg"
  "msg/HeardJoints.msg"
  "srv/QueryLockingState.srv"
  "srv/GetBeliefState.srv"
  "action/MoveJoints.action"
  DEPENDENCIES std_msgs unique_identifier_msgs
)

# Workaround for ROS 2 Jazzy installed from Python wheels: their exported
# <pkg>__rosidl_generator_py targets carry the include paths of the machine that built the
# wheels, which do not exist here, and CMake refuses to generate. Point them at this
# interpreter's headers instead. Guarded: on a normal apt install every path exists and
# nothing is changed.
get_directory_property(_jointdep_imported IMPORTED_TARGETS)
set(_jointdep_stale_targets "")
foreach(_target IN LISTS _jointdep_imported)
  if(_target MATCHES "__rosidl_generator_py$")
    get_target_property(_includes ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_includes)
      foreach(_dir IN LISTS _includes)
        if(NOT EXISTS "${_dir}")
          list(APPEND _jointdep_stale_targets ${_target})
          break()
        endif()
      endforeach()
    endif()
  endif()
endforeach()
if(_jointdep_stale_targets)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
  foreach(_target IN LISTS _jointdep_stale_targets)
    message(STATUS "jointdep_msgs: replacing non-existent include paths of ${_target}")
    set_target_properties(${_target} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endforeach()
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
