# og_agent: the GiNOD agent process (planning library + DDS adaptor)
add_executable(og_agent agent_main.cpp ginod_agent.cpp)
target_include_directories(og_agent PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(og_agent PRIVATE og_dds CLI11::CLI11 spdlog::spdlog)

# og_external_driver: an example external agent built on the IDL types and
# Fast DDS alone, nothing of common/
add_executable(og_external_driver external_driver.cpp)
target_link_libraries(og_external_driver PRIVATE og_idl)
