# Integration tests: real processes talking over DDS on this host (and in
# network namespaces the netns test makes). Each test has its own DDS domain.
add_executable(og_check og_check.cpp)
target_link_libraries(og_check PRIVATE nlohmann_json::nlohmann_json)

function(og_process_test name script)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "OG_BUILD_DIR=${PROJECT_BINARY_DIR}"
    SKIP_RETURN_CODE 77
    TIMEOUT 300)
endfunction()

og_process_test(lockstep_equivalence_e1 lockstep_equivalence.sh e1_homogeneous.yaml 31)
og_process_test(lockstep_equivalence_e2 lockstep_equivalence.sh e2_heterogeneous.yaml 32)
og_process_test(lockstep_equivalence_e3 lockstep_equivalence.sh e3_l1_vs_l0.yaml 33)
og_process_test(external_agent external_agent.sh 34)
og_process_test(realtime_e1 realtime.sh 35)
og_process_test(separate_hosts_netns netns_hosts.sh 36)
# timing-sensitive: never beside another test
set_tests_properties(realtime_e1 separate_hosts_netns PROPERTIES RUN_SERIAL TRUE)
