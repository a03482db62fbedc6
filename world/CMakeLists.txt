# og_sim: the single-process simulator (the world and every agent in one
# process, no DDS) and its seed sweep.
add_executable(og_sim sim_main.cpp)
target_link_libraries(og_sim PRIVATE og_sim_core CLI11::CLI11 spdlog::spdlog)

# og_world: the world process over DDS
add_executable(og_world world_main.cpp world_node.cpp)
target_include_directories(og_world PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(og_world PRIVATE og_dds og_sim_core CLI11::CLI11 spdlog::spdlog)
