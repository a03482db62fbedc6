find_package(benchmark REQUIRED)

# og_bench_planning: the planning core's timing figures (not a test: targets
# are read off its output, see the README).
add_executable(og_bench_planning bench_planning.cpp)
target_link_libraries(og_bench_planning PRIVATE og_planning og_sim_core benchmark::benchmark)
target_compile_definitions(og_bench_planning PRIVATE OG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# og_bench_comm: the raw DDS round trip of a WorldState between two processes
# beside the distributed lockstep episode's per-step communication overhead
# (not a test: it launches og_world and og_agent from this build directory).
add_executable(og_bench_comm bench_comm.cpp)
target_link_libraries(og_bench_comm PRIVATE og_dds CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(og_bench_comm PRIVATE
  OG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OG_BINARY_DIR="${PROJECT_BINARY_DIR}")

# og_bench_state: the bytes one planning step holds (tests/bench/scaling.sh --traffic)
add_executable(og_bench_state bench_state.cpp)
target_link_libraries(og_bench_state PRIVATE og_episode CLI11::CLI11)
