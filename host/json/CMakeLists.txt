# aie_json: the header-only JSON writer every room's machine-readable output
# uses (CLI records, metrics.json, the simulator's meta.json), so that string
# escaping lives in one place.
add_library(aie_json INTERFACE)
target_include_directories(aie_json INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
