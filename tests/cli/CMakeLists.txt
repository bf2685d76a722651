# The commands whose work lives in a library (host/cli only parses their
# options): `aie <command> --help` still shows the options; in a build without
# the library, the command fails and `aie --help` says it is not built.
foreach(entry "run|aie_pipeline" "experiment|aie_experiment" "benchmark|aie_benchmark" "classify|aie_classify"
              "enhance-tables|aie_enhance_tables")
  string(REPLACE "|" ";" entry "${entry}")
  list(GET entry 0 command)
  list(GET entry 1 lib)
  if(TARGET ${lib})
    add_test(NAME cli.help.${command} COMMAND aie ${command} --help)
    set_tests_properties(cli.help.${command} PROPERTIES LABELS unit
      PASS_REGULAR_EXPRESSION "usage: aie ${command} [^\n]*\n\naie ${command}:\n")
  else()
    add_test(NAME cli.not_built.${command} COMMAND aie ${command})
    set_tests_properties(cli.not_built.${command} PROPERTIES LABELS unit WILL_FAIL TRUE)
    add_test(NAME cli.help_lists_not_built.${command} COMMAND aie --help)
    set_tests_properties(cli.help_lists_not_built.${command} PROPERTIES LABELS unit
      PASS_REGULAR_EXPRESSION "\n  ${command} +not built: ")
  endif()
endforeach()
