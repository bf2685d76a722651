# aie_isolation: the enhancement chain in a child process (IsolatedChain), and
# aie-plugin-host, the executable that scans plugin files for the registry
# and serves the isolated chain.
add_library(aie_isolation STATIC src/isolated_chain.cpp)
target_include_directories(aie_isolation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aie_isolation PUBLIC aie_host_core PRIVATE ${CMAKE_DL_LIBS})

add_executable(aie-plugin-host src/plugin_host_main.cpp)
target_link_libraries(aie-plugin-host PRIVATE aie_isolation aie_host_core)
# Installed one level deeper than bin/, so its libraries are two levels up.
set_target_properties(aie-plugin-host PROPERTIES INSTALL_RPATH "$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS aie-plugin-host RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/aie)
