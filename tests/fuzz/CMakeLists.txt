# libFuzzer targets for the readers of what a user hands the tools: the
# mission parser, the camera YAML reader, the dataset index readers (TUM
# rgb.txt, EuRoC data.csv), the trajectory reader of `aie eval`, the map
# file reader of `aie run --load-map`, the place-recognition vocabulary
# reader and the aquavisnet plugin's model loader. Built only
# by a compiler with -fsanitize=fuzzer (clang); scripts/fuzz makes such a
# build (build-fuzz/, the libraries instrumented with fuzzer-no-link, ASan and
# UBSan) and runs each for a bounded time. Inputs that once failed live in
# regressions/<target>/ and are replayed by the unit tests of every build.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -fsanitize=fuzzer)
check_cxx_source_compiles("
#include <cstddef>
#include <cstdint>
extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }" AIE_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)

# name|library|seed files (globs under the source tree, ","-separated)
set(AIE_FUZZ_TARGETS
  "fuzz_mission|aie_host_core|config/missions/*.pbtxt,tests/missions/*.pbtxt"
  "fuzz_camera_yaml|aie_camera|tests/fixtures/camera/*.yaml,config/cameras/*.yaml"
  "fuzz_dataset_index|aie_dataset|tests/fixtures/datasets/*/rgb.txt,tests/fixtures/datasets/*/mav0/cam0/data.csv"
  "fuzz_trajectory|aie_eval|tests/fixtures/trajectories/*"
  "fuzz_map_file|aie_slam_io|tests/fixtures/maps/*.aiemap"
  "fuzz_vocabulary_load|aie_place|tests/fixtures/vocabulary/*.aievoc"
  "fuzz_onnx_model|aie_aquavisnet_load|plugins/aquavisnet/models/*.onnx,tests/fixtures/onnx/*.onnx")

# Every target's harness, with a main of its own that feeds it the files
# given on the command line: the regressions run as unit tests under gcc too.
foreach(entry ${AIE_FUZZ_TARGETS})
  string(REPLACE "|" ";" entry "${entry}")
  list(GET entry 0 name)
  list(GET entry 1 lib)
  list(GET entry 2 seed_globs)
  if(NOT TARGET ${lib})
    continue()
  endif()
  string(REPLACE "," ";" seed_globs "${seed_globs}")
  set(seeds)
  foreach(g ${seed_globs})
    file(GLOB found ${PROJECT_SOURCE_DIR}/${g})
    list(APPEND seeds ${found})
  endforeach()
  add_executable(${name}_replay ${name}.cpp replay_main.cpp)
  target_link_libraries(${name}_replay PRIVATE ${lib} Boost::filesystem)
  target_include_directories(${name}_replay PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # The vocabulary harness reseals inputs with the place tests' helper.
  set(extra_include ${PROJECT_SOURCE_DIR}/tests/place)
  if(name STREQUAL fuzz_vocabulary_load)
    target_include_directories(${name}_replay PRIVATE ${extra_include})
  endif()
  file(GLOB regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}/*)
  add_test(NAME fuzz.replay.${name} COMMAND ${name}_replay ${seeds} ${regressions})
  set_tests_properties(fuzz.replay.${name} PROPERTIES LABELS unit)
  # The seeds, for scripts/fuzz to start its corpus from.
  string(REPLACE ";" "\n" seed_lines "${seeds}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${name}.seeds "${seed_lines}\n")
  if(AIE_HAVE_LIBFUZZER)
    add_executable(${name} ${name}.cpp)
    target_link_libraries(${name} PRIVATE ${lib} Boost::filesystem)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    if(name STREQUAL fuzz_vocabulary_load)
      target_include_directories(${name} PRIVATE ${extra_include})
    endif()
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
