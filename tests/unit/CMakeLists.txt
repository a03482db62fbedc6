# util/: files created without following links, bounded whole-file reads,
# the string checks
og_unit_test(test_files files_test.cpp)
target_link_libraries(test_files PRIVATE og_util)
# scenario/ and record/
og_unit_test(test_scenario scenario_test.cpp)
target_link_libraries(test_scenario PRIVATE og_scenario)
og_unit_test(test_record record_test.cpp)
target_link_libraries(test_record PRIVATE og_record og_planning)

# model/, cost/, game/, opinion/, planning/, sim/ (below)
og_unit_test(test_model model_test.cpp)
target_link_libraries(test_model PRIVATE og_model)
og_unit_test(test_cost cost_test.cpp)
target_link_libraries(test_cost PRIVATE og_episode)
# (not in the sanitizer build: its subject, the LQ game's fixed-size
# templates, would compile there without the sanitizers, see og_unsanitized)
if(NOT OG_SANITIZE)
  og_unit_test(test_lq_game lq_game_test.cpp)
  target_link_libraries(test_lq_game PRIVATE og_game)
endif()
og_unit_test(test_ilq ilq_test.cpp)
target_link_libraries(test_ilq PRIVATE og_episode)
# game/: converged subgames are local feedback Nash equilibria (no player
# gains by a small deviation of its own)
og_unit_test(test_nash nash_test.cpp)
target_link_libraries(test_nash PRIVATE og_sim_core)
og_unit_test(test_ginod ginod_test.cpp)
target_link_libraries(test_ginod PRIVATE og_episode)
og_unit_test(test_qmdp qmdp_test.cpp)
target_link_libraries(test_qmdp PRIVATE og_episode)
og_unit_test(test_sim sim_test.cpp)
target_link_libraries(test_sim PRIVATE og_sim_core og_util)

# dds/: the XML profiles agree with the built-in QoS
og_unit_test(test_dds_qos dds_qos_test.cpp)
target_link_libraries(test_dds_qos PRIVATE og_dds)

# episode/: the problem from a scenario, the episode core, the opinion book
og_unit_test(test_episode episode_test.cpp)
target_link_libraries(test_episode PRIVATE og_sim_core)

# episode/messages: each sample type's check of its own fields
og_unit_test(test_messages messages_test.cpp)
target_link_libraries(test_messages PRIVATE og_episode)

# world/referee: the world's refereeing without a transport
og_unit_test(test_referee referee_test.cpp)
target_link_libraries(test_referee PRIVATE og_referee)

# the robust model end to end (deploy/scenarios/*_robust.yaml)
og_unit_test(test_robust robust_test.cpp)
target_link_libraries(test_robust PRIVATE og_sim_core)

# episode/shared_solving: the split, the flat form and its checks, and shared
# steps equal to solving alone
og_unit_test(test_shared_solving shared_solving_test.cpp)
target_link_libraries(test_shared_solving PRIVATE og_episode)

# game/interaction_groups and the subgames assembled from them
og_unit_test(test_groups groups_test.cpp)
target_link_libraries(test_groups PRIVATE og_sim_core)

# documents: every relative Markdown link and every citation of the model
# specification (common/model.md) resolves inside the repository; the
# self-test shows the check fails on a tree with known faults
add_test(NAME doc_links COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/doc_links.sh ${PROJECT_SOURCE_DIR})
add_test(NAME doc_links_self_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/doc_links.sh --self-test)
set_tests_properties(doc_links doc_links_self_test PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

# format: every tracked C/C++ file as clang-format (.clang-format) leaves it
add_test(NAME format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/format.sh ${PROJECT_SOURCE_DIR})
add_test(NAME format_self_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/format.sh --self-test)
set_tests_properties(format format_self_test PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

# episode/agent_core: the GiNOD agent's protocol without a transport, on a fake clock
og_unit_test(test_agent_core agent_core_test.cpp)
target_link_libraries(test_agent_core PRIVATE og_sim_core)

# layers: every #include names a header of the includer's own target or of a
# target it links (the graph and the exposed folders read from a configure of
# the tree, the top-level CMakeLists.txt); the self-test plants an upward include,
# an unlinked one and a source folder on an include path, and sees it fail
add_test(NAME layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers.sh ${PROJECT_SOURCE_DIR})
add_test(NAME layers_self_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers.sh --self-test ${PROJECT_SOURCE_DIR})
set_tests_properties(layers layers_self_test PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 120)

# world/bridge: the Foxglove protocol and the scene's messages without a socket
if(TARGET og_bridge_core)
  og_unit_test(test_bridge bridge_test.cpp)
  target_link_libraries(test_bridge PRIVATE og_bridge_core)
endif()
