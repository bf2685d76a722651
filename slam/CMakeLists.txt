# slam/: the monocular SLAM core (filled by the SLAM issues).
foreach(d camera)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
