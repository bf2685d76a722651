# host/: everything around the plugins and the SLAM core.
#   json/     the header-only JSON writer shared by every room
#   proto/    the host's own messages: the mission file's schema
#   slam_settings/ a mission's slam { } onto the SLAM core's Config
#   core/     plugin discovery and loading, mission files, the enhancement chain
#   isolation/ the plugin scanner subprocess and the enhancement chain in a child process
#   metrics/  no-reference image quality metrics
#   dataset/  sequence readers (TUM, EuRoC, image folder, video)
#   sim/      the underwater sequence simulator
#   eval/     trajectory evaluation (ATE, RPE)
#   classify/ `aie classify`: a classifier plugin over image files, accuracy
#   enhance_tables/ `aie enhance-tables`: the paper's Tables 2-3 on real images
#   pipeline/ the main loop of `aie run`
#   experiment/ `aie experiment`: conditions x missions on simulated sequences
#   benchmark/ `aie benchmark`: missions over independent sequences, N runs each
#   cli/      the `aie` command and its subcommands

# A library that cannot be built here says so at configure time and leaves
# the reason for host/cli, which lists its command as not built.
function(aie_not_built target reason)
  message(STATUS "${target} not built: ${reason}")
  set_property(GLOBAL PROPERTY AIE_NOT_BUILT_${target} "${reason}")
endfunction()

foreach(d json proto metrics slam_settings core isolation dataset sim eval classify enhance_tables pipeline experiment benchmark cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
