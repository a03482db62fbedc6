# scenario/ and record/
og_unit_test(test_scenario scenario_test.cpp)
target_link_libraries(test_scenario PRIVATE og_scenario)
og_unit_test(test_record record_test.cpp)
target_link_libraries(test_record PRIVATE og_record)

# model/, cost/, game/, opinion/, planning/, sim/ (below)
