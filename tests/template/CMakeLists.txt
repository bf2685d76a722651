# Install this build, build every examples/ plugin against the install
# with find_package, run its own unit test, then load it through the host.
# A sanitizer build passes its AIE_SANITIZE on: the installed libaie_proto is
# then instrumented, and so the examples must be too.
add_test(NAME template.out_of_tree_plugin
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
    "${AIE_SANITIZE}")
set_tests_properties(template.out_of_tree_plugin PROPERTIES LABELS e2e TIMEOUT 900)
