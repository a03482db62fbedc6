# og_sim: the single-process simulator (the world and every agent in one
# process, no DDS) and its seed sweep.
add_executable(og_sim sim_main.cpp)
target_link_libraries(og_sim PRIVATE og_sim_core CLI11::CLI11 spdlog::spdlog)

# og_world: the world process: the episode core and the referee (no DDS in
# either), behind a Fast DDS adaptor (world_node.cpp)
add_library(og_referee STATIC referee.cpp)
# of world/, only referee.hpp is og_referee's (the top-level CMakeLists.txt)
og_headers(og_referee PUBLIC BASE ${PROJECT_SOURCE_DIR} world/referee.hpp)
target_link_libraries(og_referee PUBLIC og_episode PRIVATE spdlog::spdlog)
add_executable(og_world world_main.cpp world_node.cpp)
og_headers(og_world PRIVATE BASE ${PROJECT_SOURCE_DIR} world/world_node.hpp)
target_link_libraries(og_world PRIVATE og_referee og_dds CLI11::CLI11 spdlog::spdlog)
add_subdirectory(bridge)
