find_package(benchmark REQUIRED)

# og_bench_planning: the planning core's timing figures (not a test: targets
# are read off its output, see the README).
add_executable(og_bench_planning bench_planning.cpp)
target_link_libraries(og_bench_planning PRIVATE og_planning og_sim_core benchmark::benchmark)
target_compile_definitions(og_bench_planning PRIVATE OG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
