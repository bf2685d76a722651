# The C header must stay C99: compiled by the C compiler with -pedantic -Werror.
add_test(NAME plugin_api.header_compiles_as_c99
  COMMAND ${CMAKE_C_COMPILER} -std=c99 -Wall -Wextra -pedantic -Werror -fsyntax-only
          -I${PROJECT_SOURCE_DIR}/plugin-api/include ${CMAKE_CURRENT_SOURCE_DIR}/header_is_c99.c)
set_tests_properties(plugin_api.header_compiles_as_c99 PROPERTIES LABELS unit)

# The layout of every public struct, pinned in C (C11 for _Static_assert):
# against the current header, and its 1.0 part against the frozen 1.0 header.
add_test(NAME plugin_api.layout_is_pinned
  COMMAND ${CMAKE_C_COMPILER} -std=c11 -Wall -Wextra -pedantic -Werror -fsyntax-only
          -I${PROJECT_SOURCE_DIR}/plugin-api/include ${CMAKE_CURRENT_SOURCE_DIR}/abi_layout.c)
add_test(NAME plugin_api.layout_1_0_is_unchanged
  COMMAND ${CMAKE_C_COMPILER} -std=c11 -Wall -Wextra -pedantic -Werror -fsyntax-only -DAIE_LAYOUT_1_0
          -I${CMAKE_CURRENT_SOURCE_DIR}/abi_1_0 ${CMAKE_CURRENT_SOURCE_DIR}/abi_layout.c)
set_tests_properties(plugin_api.layout_is_pinned plugin_api.layout_1_0_is_unchanged PROPERTIES LABELS unit)

aie_add_test(test_plugin_api SOURCES test_proto_golden.cpp test_sdk_params.cpp LIBS AIE::plugin_sdk)
target_compile_definitions(test_plugin_api PRIVATE AIE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
