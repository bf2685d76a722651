aie_add_builtin_plugin(fusion SOURCES plugin.cpp fusion_strategy.cpp)
