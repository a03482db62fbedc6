# og_agent: the GiNOD agent process (planning library + DDS adaptor)
add_executable(og_agent agent_main.cpp ginod_agent.cpp)
og_headers(og_agent PRIVATE BASE ${PROJECT_SOURCE_DIR} agents/ginod_agent.hpp)
target_link_libraries(og_agent PRIVATE og_dds CLI11::CLI11 spdlog::spdlog)

# og_external_driver: an example external agent built on the IDL types and
# Fast DDS alone, nothing of common/
add_executable(og_external_driver external_driver.cpp)
target_link_libraries(og_external_driver PRIVATE og_idl)

# og_cyclone_driver: the same external agent in C on Eclipse Cyclone DDS, an
# interoperability example (idl/README.md, "Other DDS vendors"). Built only
# where Cyclone DDS and its IDL compiler are installed (Debian 12:
# cyclonedds-dev cyclonedds-tools). Its C types are generated from
# idl/opinion_game.idl at build time by Cyclone's idlc into this build
# directory (never committed).
find_package(CycloneDDS CONFIG QUIET)
find_program(OG_CYCLONE_IDLC idlc)
if(CycloneDDS_FOUND AND OG_CYCLONE_IDLC)
  enable_language(C)
  idlc_generate(TARGET og_idl_cyclone FILES ${PROJECT_SOURCE_DIR}/idl/opinion_game.idl)
  # its header, included as "opinion_game.h" (the top-level CMakeLists.txt)
  og_headers(og_idl_cyclone INTERFACE BASE ${CMAKE_CURRENT_BINARY_DIR} opinion_game.h)
  add_executable(og_cyclone_driver cyclone_driver.c)
  # ISO C11 (no GNU extensions): also -ffp-contract=off, so the control law
  # rounds exactly as og_external_driver's does
  set_target_properties(og_cyclone_driver PROPERTIES
    C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_link_libraries(og_cyclone_driver PRIVATE og_idl_cyclone CycloneDDS::ddsc)
  # generated code: not ours to warn about
  set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/opinion_game.c
    PROPERTIES COMPILE_OPTIONS -w)
else()
  message(STATUS "Cyclone DDS (cyclonedds-dev, cyclonedds-tools) not found: "
                 "og_cyclone_driver is not built")
endif()
