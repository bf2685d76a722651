# host/: everything around the plugins and the SLAM core.
#   json/     the header-only JSON writer shared by every room
#   core/     plugin discovery and loading, mission files, the enhancement chain
#   metrics/  no-reference image quality metrics
#   dataset/  sequence readers (TUM, EuRoC, image folder, video)
#   sim/      the underwater sequence simulator
#   eval/     trajectory evaluation (ATE, RPE)
#   pipeline/ the main loop of `aie run`
#   benchmark/ `aie benchmark`: missions over independent sequences, N runs each
#   cli/      the `aie` command and its subcommands
foreach(d json metrics core dataset sim eval pipeline benchmark cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
