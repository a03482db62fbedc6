# og_bridge: an observer on the world's side: it reads the world's DDS topics
# (never writes) or a record, and serves them over the Foxglove WebSocket
# protocol and as a browser page (deploy/README.md, "Watching an episode").
#
# The WebSocket server is Debian's websocketpp (libwebsocketpp-dev, header
# only) on standalone asio (libasio-dev). websocketpp 0.8.2 does not compile
# as C++20 (the template-id destructors of its loggers), so og_ws_server, its
# one translation unit, is built as C++17 behind ws_server.hpp, a C++17-clean
# header that shows nothing of the library; the rest stays C++20.
find_path(WEBSOCKETPP_INCLUDE_DIR websocketpp/server.hpp)
find_path(ASIO_INCLUDE_DIR asio.hpp)
if(NOT WEBSOCKETPP_INCLUDE_DIR OR NOT ASIO_INCLUDE_DIR)
  message(WARNING "websocketpp or asio not found (deploy/setup.sh installs libwebsocketpp-dev "
                  "and libasio-dev): og_bridge is not built")
  return()
endif()
find_package(Threads REQUIRED)

# ws_server.hpp alone (og_ws_api): what the protocol names of the server
# (its client ids), without its code, so that a test of the protocol does not
# compile the server
add_library(og_ws_api INTERFACE)
og_headers(og_ws_api INTERFACE BASE ${PROJECT_SOURCE_DIR} world/bridge/ws_server.hpp)
add_library(og_ws_server STATIC ws_server.cpp)
set_target_properties(og_ws_server PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(og_ws_server PUBLIC og_ws_api)
target_include_directories(og_ws_server SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR} ${ASIO_INCLUDE_DIR})
target_compile_definitions(og_ws_server PRIVATE ASIO_STANDALONE)
target_link_libraries(og_ws_server PRIVATE Threads::Threads)

# the Foxglove protocol and the scene's JSON: no DDS, no sockets (unit tested)
add_library(og_bridge_core STATIC foxglove.cpp scene.cpp)
og_headers(og_bridge_core PUBLIC BASE ${PROJECT_SOURCE_DIR}
  world/bridge/foxglove.hpp world/bridge/scene.hpp)
# foxglove.hpp names the server's client ids (og_ws_api), not its code
target_link_libraries(og_bridge_core PUBLIC og_ws_api og_record og_scenario og_opinion
  nlohmann_json::nlohmann_json)

# the browser page, built into the binary (generated in the build tree)
set(OG_VIEW_HTML_SRC ${CMAKE_CURRENT_SOURCE_DIR}/view.html)
set(OG_VIEW_HTML_CPP ${CMAKE_CURRENT_BINARY_DIR}/view_html.cpp)
add_custom_command(OUTPUT ${OG_VIEW_HTML_CPP}
  COMMAND ${CMAKE_COMMAND} -DIN=${OG_VIEW_HTML_SRC} -DOUT=${OG_VIEW_HTML_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_html.cmake
  DEPENDS ${OG_VIEW_HTML_SRC} ${CMAKE_CURRENT_SOURCE_DIR}/embed_html.cmake
  COMMENT "embedding the bridge's browser page")

add_executable(og_bridge bridge_main.cpp bridge.cpp ${OG_VIEW_HTML_CPP})
og_headers(og_bridge PRIVATE BASE ${PROJECT_SOURCE_DIR} world/bridge/bridge.hpp)
target_link_libraries(og_bridge PRIVATE og_bridge_core og_ws_server og_dds CLI11::CLI11
  spdlog::spdlog)
