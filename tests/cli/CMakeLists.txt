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

# --plugin-path promises its folders are searched first: a folder that is not
# there is an error naming it, not silently the built-in copy of a plugin.
add_test(NAME cli.plugin_path_missing_folder COMMAND aie plugins --plugin-path ${CMAKE_CURRENT_BINARY_DIR}/no_such_plugin_dir)
set_tests_properties(cli.plugin_path_missing_folder PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "aie plugins: --plugin-path [^\n]*no_such_plugin_dir: no such file or directory")

# The global --log-level is taken out before the dispatch, so only aie --help
# can tell a user it exists.
add_test(NAME cli.help_lists_log_level COMMAND aie --help)
set_tests_properties(cli.help_lists_log_level PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "\n  --log-level L +trace\\|debug\\|info\\|warn\\|error\\|off")
