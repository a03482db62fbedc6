# The planning library, one target per concept of the paper, layered from the
# bottom up (deploy/layers.sh prints the layers, common/README.md shows them):
# a target links only those below it.
# None of them links DDS: the world and agent processes wrap these.

# Concept headers are included as "concept/file.hpp"; og_headers
# (the top-level CMakeLists.txt) puts a concept's folder, and only it, on the
# include path of its target and of what links that target, so a folder
# includes only from the targets its target links.

# util/: field lists, order statistics, the portable normal generator, the log rate
# limit, the state-period estimate, files created new and bounded reads, the
# string checks and command-line bounds (header only; cli_bounds.hpp for
# programs that use CLI11)
add_library(og_util INTERFACE)
og_headers(og_util INTERFACE util)

# model/: vehicle dynamics, the N-vehicle product system, the road and
# station, the safe control (header only)
add_library(og_model INTERFACE)
og_headers(og_model INTERFACE model)
target_link_libraries(og_model INTERFACE og_util Eigen3::Eigen)

# cost/: the stage-cost terms of model.md section 3 and a player's cost
add_library(og_cost cost/cost_terms.cpp cost/player_cost.cpp cost/stage_cost.cpp)
og_headers(og_cost PUBLIC cost)
target_link_libraries(og_cost PUBLIC og_model)

# game/: LQ game (coupled Riccati), iLQ solver, subgames, interaction groups
find_package(Threads REQUIRED)
add_library(og_game game/ilq_solver.cpp game/subgames.cpp game/interaction_groups.cpp)
og_headers(og_game PUBLIC game)
target_link_libraries(og_game PUBLIC og_cost PRIVATE Threads::Threads)
og_unsanitized(game/ilq_solver.cpp)

# opinion/: softmax, values, GiNOD, Price of Indecision, attention
add_library(og_opinion opinion/ginod.cpp)
og_headers(og_opinion PUBLIC opinion)
target_link_libraries(og_opinion PUBLIC og_game)

# planning/: L0- and L1-QMDP and one agent's planning step
add_library(og_planning planning/qmdp.cpp planning/agent_planner.cpp planning/safety_filter.cpp
            planning/reachability.cpp)
og_headers(og_planning PUBLIC planning)
target_link_libraries(og_planning PUBLIC og_opinion PRIVATE NLopt::nlopt)

# scenario/: the YAML scenario (an aggregate of the concepts' configs), its
# validation, digest and reference. Each config is defined beside the concept
# it configures (cost/, game/, opinion/, planning/), so scenario/ sits above
# planning/ and links it; it uses the configs' headers only
add_library(og_scenario scenario/scenario_loader.cpp)
og_headers(og_scenario PUBLIC scenario)
target_link_libraries(og_scenario PUBLIC og_planning PRIVATE yaml-cpp)

# record/: episode record, summary, trajectory.csv, summary.json, episode.png,
# progress lines
add_library(og_record record/record.cpp record/plot.cpp)
og_headers(og_record PUBLIC record)
target_link_libraries(og_record PUBLIC og_scenario PRIVATE og_planning nlohmann_json::nlohmann_json)
target_compile_definitions(og_record PRIVATE OG_GNUPLOT="${GNUPLOT_EXECUTABLE}")

# episode/: from a scenario to the planning objects and the initial state;
# the transport-free episode core (physics, fallbacks, record) and the
# opinion book a distributed agent keeps, the agent's protocol without
# transport (the agent core), and the protocol's samples with their checks
add_library(og_episode episode/problem.cpp episode/stepper.cpp episode/opinion_book.cpp
  episode/shared_solving.cpp episode/agent_core.cpp episode/messages.cpp)
og_headers(og_episode PUBLIC episode)
target_link_libraries(og_episode PUBLIC og_planning og_record og_scenario PRIVATE fmt::fmt)

# sim/: the single-process receding-horizon simulator and the seed sweep
add_library(og_sim_core sim/simulator.cpp sim/sweep.cpp)
og_headers(og_sim_core PUBLIC sim)
target_link_libraries(og_sim_core PUBLIC og_episode)

# dds/: the DDS adaptor (participant, topics, QoS, sample conversion). Only
# the world and agent processes link it; nothing above does.
add_library(og_dds dds/participant.cpp dds/convert.cpp)
og_headers(og_dds PUBLIC dds)
target_link_libraries(og_dds PUBLIC og_idl og_episode)
