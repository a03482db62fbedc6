# Integration tests: real processes talking over DDS on this host (and in
# network namespaces the netns test makes). Each test has its own DDS domain.
add_executable(og_check og_check.cpp)
target_link_libraries(og_check PRIVATE nlohmann_json::nlohmann_json)

# Test tiers (ctest -L): every test here is "integration" unless it is marked
# "system" below (whole-episode sweeps, robustness runs, real time) or "unit"
# (fast, no DDS).
function(og_process_test name script)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "OG_BUILD_DIR=${PROJECT_BINARY_DIR}"
    SKIP_RETURN_CODE 77
    TIMEOUT 300
    LABELS integration)
endfunction()

og_process_test(lockstep_equivalence_e1 lockstep_equivalence.sh e1_homogeneous.yaml 31)
og_process_test(lockstep_equivalence_e2 lockstep_equivalence.sh e2_heterogeneous.yaml 32)
og_process_test(lockstep_equivalence_e3 lockstep_equivalence.sh e3_l1_vs_l0.yaml 33)
og_process_test(lockstep_equivalence_e1_robust lockstep_equivalence.sh e1_homogeneous_robust.yaml 37)
og_process_test(lockstep_equivalence_e3_robust lockstep_equivalence.sh e3_l1_vs_l0_robust.yaml 38)
og_process_test(lockstep_equivalence_three_cars lockstep_equivalence.sh three_cars.yaml 39)
# every agent solving every subgame itself (--shared-solving off)
og_process_test(lockstep_equivalence_e1_alone lockstep_equivalence.sh e1_homogeneous.yaml 40 alone)
# five cars in interaction groups of at most three (solver.max_players 3)
og_process_test(lockstep_equivalence_five_cars_groups lockstep_equivalence.sh
  five_cars_robust.yaml 61 groups)
# eight cars on four booths in groups of at most two
og_process_test(lockstep_equivalence_eight_cars_four_booths lockstep_equivalence.sh
  eight_cars_four_booths_robust.yaml 82 groups)
og_process_test(external_agent external_agent.sh 34)
# E1 in real time: where og_bridge is built, bridge_realtime (below) runs this
# episode with the bridge and a client watching and checks the same, so the
# real-time run is not made twice
if(NOT TARGET og_bridge)
  og_process_test(realtime_e1 realtime.sh 35)
  set_tests_properties(realtime_e1 PROPERTIES RUN_SERIAL TRUE LABELS system TIMEOUT 900)
endif()
og_process_test(separate_hosts_netns netns_hosts.sh 36)
# timing-sensitive: never beside another test
set_tests_properties(separate_hosts_netns PROPERTIES RUN_SERIAL TRUE)
# sixteen cars, the world on one host and four agents on each of four more;
# lockstep, so it may run beside another test
og_process_test(separate_hosts_netns_sixteen_cars netns_traffic.sh 83)
# planner.reachable_games: eight cars with every booth an option
og_process_test(reachable_games reachable_games.sh)

# DDS Security (deploy/security): a probe participant that subscribes and
# forges samples with any identity, and the secure runs. Domains 50-59.
add_executable(og_dds_probe dds_probe.cpp)
target_link_libraries(og_dds_probe PRIVATE og_dds CLI11::CLI11 nlohmann_json::nlohmann_json)
og_process_test(secure_e1 secure_e1.sh 50)
og_process_test(secure_rogue_rejected secure_rogue.sh 51)
og_process_test(secure_partition_denied secure_partition.sh 52)
og_process_test(secure_separate_hosts_netns secure_netns.sh 53 lan)
og_process_test(secure_separate_hosts_netns_peers secure_netns.sh 54 peers)
# timing-sensitive (handshakes on 2 cores) and namespaces: never beside another test
set_tests_properties(secure_e1 secure_rogue_rejected secure_partition_denied
  secure_separate_hosts_netns secure_separate_hosts_netns_peers PROPERTIES RUN_SERIAL TRUE)

# faults and bad input
add_executable(og_inject inject.cpp)
target_link_libraries(og_inject PRIVATE og_dds CLI11::CLI11 nlohmann_json::nlohmann_json)
# a vehicle's owner that sends only invalid opinions (bad_owner.sh)
add_executable(og_bad_owner bad_owner.cpp)
target_link_libraries(og_bad_owner PRIVATE og_dds CLI11::CLI11 nlohmann_json::nlohmann_json)
og_process_test(bad_owner bad_owner.sh 66)
add_executable(og_garbage garbage.cpp)
target_link_libraries(og_garbage PRIVATE fastrtps CLI11::CLI11 nlohmann_json::nlohmann_json)
og_process_test(bad_input bad_input.sh 41)
og_process_test(fault_agent_restart fault_agent_restart.sh 42)
og_process_test(fault_world_killed fault_world_killed.sh 43)
og_process_test(bad_arguments bad_arguments.sh)
og_process_test(world_start world_start.sh 44)
set_tests_properties(fault_agent_restart fault_world_killed PROPERTIES RUN_SERIAL TRUE)
# two minutes of real-time episodes on cores 0-1 with every process's memory
# watched (deploy/soak.sh); timing-sensitive, so alone
og_process_test(soak_short soak_short.sh 60)
set_tests_properties(soak_short PROPERTIES RUN_SERIAL TRUE)

# the paper's experiments over seeds (single process)
og_process_test(sweep_outcomes sweep_outcomes.sh)
# the contested booth over 12 seeds, car 1 on L1 and on L0: safe, live, contested
og_process_test(contested_sweep contested_sweep.sh)
# identity from the writer: probes signing as another vehicle's agent (plain mode)
og_process_test(forged_identity forged_identity.sh 45)
set_tests_properties(forged_identity PROPERTIES RUN_SERIAL TRUE)
# an agent on another DDS vendor: car 2 on og_cyclone_driver (C, Cyclone DDS)
# reproduces the og_external_driver episode (lockstep, so not timing-sensitive;
# skipped without Cyclone DDS)
og_process_test(cyclone_agent cyclone_agent.sh 46)
# an agent paused past its lease is re-admitted when it resumes
og_process_test(fault_agent_pause fault_agent_pause.sh 47)
set_tests_properties(fault_agent_pause PROPERTIES RUN_SERIAL TRUE)
# the disk fills while recording: ABORTED, and what was recorded stays valid
og_process_test(record_disk_full record_disk_full.sh 48)
# record names in --out that are links: refused, their targets untouched;
# --out itself a link to a folder works
og_process_test(record_symlinks record_symlinks.sh 80)
# announcements with an unknown kind or policy or a bad string take no vehicle
og_process_test(bad_announcement bad_announcement.sh 81)
# two worlds on one domain: one leaves at once, the agents follow the other
og_process_test(two_worlds two_worlds.sh 49)
# SIGTERM with samples in flight (the world under valgrind's memcheck)
og_process_test(shutdown_under_traffic shutdown_under_traffic.sh 56)
set_tests_properties(shutdown_under_traffic PROPERTIES RUN_SERIAL TRUE)
# malformed opinions from another participant in flight from before the start
# (tests/integration/garbage.cpp): all kinds together, and each kind that
# used to change an episode alone; the run starts and equals og_sim's
og_process_test(malformed_opinions malformed_opinions.sh 70)
og_process_test(malformed_opinions_far_key malformed_opinions.sh 71 far_key)
og_process_test(malformed_opinions_str_huge malformed_opinions.sh 72 str_huge)
og_process_test(malformed_opinions_seq_huge malformed_opinions.sh 73 seq_huge)
og_process_test(malformed_opinions_empty malformed_opinions.sh 74 empty)
# a flood from another process on this host costs no deadline: E1 in real
# time (calibrated under the flood), plain and under DDS Security with
# flooders that have no permission (timing-sensitive, so alone)
og_process_test(flood_realtime_plain flood_realtime.sh 76 plain)
og_process_test(flood_realtime_secure flood_realtime.sh 75 secure)
set_tests_properties(flood_realtime_plain flood_realtime_secure PROPERTIES RUN_SERIAL TRUE
  LABELS system TIMEOUT 900)
# the world's memory under floods of samples it refuses
og_process_test(flood_memory flood_memory.sh 57)
set_tests_properties(flood_memory PROPERTIES RUN_SERIAL TRUE)
# four cars, two booths: the robust model safe and live, the paper's runs through
og_process_test(four_cars four_cars.sh)
# three cars in real time on cores 0-1: every deadline met (timing-sensitive)
og_process_test(realtime_three_cars realtime_three_cars.sh 58)
set_tests_properties(realtime_three_cars PROPERTIES RUN_SERIAL TRUE)
# shared subgame solving: a late and then a dead sharer cost the others no
# deadline (real time, so alone)
og_process_test(fault_shared_solving fault_shared_solving.sh 59)
set_tests_properties(fault_shared_solving PROPERTIES RUN_SERIAL TRUE)

# every script a user runs answers --help (and -h) with its usage, status 0;
# needs no build and no DDS
og_process_test(scripts_help scripts_help.sh)
set_tests_properties(scripts_help PROPERTIES LABELS unit TIMEOUT 60)
# launch.sh with a build folder that is a symbolic link, and what it prints at the end
og_process_test(launch_symlinked_build launch_symlinked_build.sh 62)

# the system tier: whole-episode sweeps and robustness runs (single process),
# and the real-time runs (each first calibrates its time scale to this
# machine: calibrate_scale in lib.sh, hence the longer time limits)
set_tests_properties(sweep_outcomes contested_sweep four_cars PROPERTIES LABELS system)
set_tests_properties(realtime_three_cars fault_shared_solving PROPERTIES
  LABELS system TIMEOUT 900)
set_tests_properties(soak_short PROPERTIES LABELS system TIMEOUT 1200)
# deploy/report.sh (the outcome tables generated from og_sim runs) on a small
# subset: a row per run with plausible values, agreeing with its sweep.csv
og_process_test(report_quick report_quick.sh)
set_tests_properties(report_quick PROPERTIES LABELS system)

# og_bridge (world/bridge): the node packages of tests/integration/bridge
# (a real Foxglove client, the Foxglove schemas, a JSON-schema validator, a
# headless browser driver) installed from the npm registry into the build
# tree first; then the bridge beside a lockstep E1 under load and with bad
# samples, a replay with the browser page in headless Chromium, and beside
# E1 in real time (timing-sensitive, so alone)
if(TARGET og_bridge)
  add_test(NAME bridge_npm_setup
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bridge/npm_setup.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(bridge_npm_setup PROPERTIES FIXTURES_SETUP bridge_npm
    SKIP_RETURN_CODE 77 TIMEOUT 700 LABELS integration)
  og_process_test(bridge_live bridge_live.sh 64)
  og_process_test(bridge_replay bridge_replay.sh)
  og_process_test(bridge_realtime bridge_realtime.sh 65)
  set_tests_properties(bridge_live bridge_replay bridge_realtime PROPERTIES
    FIXTURES_REQUIRED bridge_npm)
  set_tests_properties(bridge_realtime PROPERTIES RUN_SERIAL TRUE LABELS system TIMEOUT 900)
endif()
