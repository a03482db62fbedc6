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
og_unit_test(test_lq_game lq_game_test.cpp)
target_link_libraries(test_lq_game PRIVATE og_game)
og_unit_test(test_ilq ilq_test.cpp)
target_link_libraries(test_ilq PRIVATE og_episode)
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

# world/bridge: the Foxglove protocol and the scene's messages without a socket
if(TARGET og_bridge_core)
  og_unit_test(test_bridge bridge_test.cpp)
  target_link_libraries(test_bridge PRIVATE og_bridge_core)
endif()
