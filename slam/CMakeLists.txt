# slam/: the monocular SLAM core (filled by the SLAM issues).
foreach(d camera place)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()

# aie_slam: ORB features, two-view initialisation, tracking, local mapping and
# bundle adjustment (Ceres). Needs the camera model.
if(TARGET aie_camera)
  add_library(aie_slam
    src/data/camera_geometry.cpp
    src/data/frame.cpp
    src/data/keyframe.cpp
    src/data/map.cpp
    src/data/keyframe_database.cpp
    src/data/atlas_transfer.cpp
    src/feature/orb_extractor.cpp
    src/feature/orb_matcher.cpp
    src/geometry/two_view.cpp
    src/optimize/bundle_adjustment.cpp
    src/module/initializer.cpp
    src/module/keyframe_policy.cpp
    src/module/pre_init_poser.cpp
    src/module/trajectory_recorder.cpp
    src/module/tracking.cpp
    src/module/local_mapping.cpp
    src/module/relocalizer.cpp
    src/geometry/sim3_solver.cpp
    src/feature/sim3_search.cpp
    src/optimize/sim3_refinement.cpp
    src/optimize/pose_graph.cpp
    src/module/loop_detector.cpp
    src/module/loop_correction.cpp
    src/module/global_ba.cpp
    src/module/loop_closing.cpp
    src/module/map_merge.cpp
    src/module/map_health.cpp
    src/log.cpp
    src/system.cpp)
  target_include_directories(aie_slam PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(aie_slam
    PUBLIC aie_camera aie_place Eigen3::Eigen opencv_core
    PRIVATE Ceres::ceres opencv_imgproc opencv_features2d opencv_calib3d Threads::Threads)
  # Relocalisation's vocabulary when Config::vocabulary is empty: the shipped
  # file in the source tree (build-tree runs), then where `install` puts it.
  target_compile_definitions(aie_slam PRIVATE
    AIE_SLAM_VOCABULARY_BUILD="${AIE_PLACE_VOCABULARY}"
    AIE_SLAM_VOCABULARY_INSTALL="${CMAKE_INSTALL_FULL_DATADIR}/aie/vocabulary/orb_k10_L5.aievoc")
endif()

# aie_slam_io: map files (io/README.md), with Protobuf, outside the core.
if(TARGET aie_slam AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/io/CMakeLists.txt)
  add_subdirectory(io)
endif()
