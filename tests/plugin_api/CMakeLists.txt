# The C header must stay C99: compiled by the C compiler with -pedantic -Werror.
add_test(NAME plugin_api.header_compiles_as_c99
  COMMAND ${CMAKE_C_COMPILER} -std=c99 -Wall -Wextra -pedantic -Werror -fsyntax-only
          -I${PROJECT_SOURCE_DIR}/plugin-api/include ${CMAKE_CURRENT_SOURCE_DIR}/header_is_c99.c)
set_tests_properties(plugin_api.header_compiles_as_c99 PROPERTIES LABELS unit)

aie_add_test(test_plugin_api SOURCES test_proto_roundtrip.cpp test_sdk_params.cpp LIBS AIE::plugin_sdk)
