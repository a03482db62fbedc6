# og_idl: the DDS types of opinion_game.idl, generated at build time by
# Debian's fastddsgen (never committed) into the build tree.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(OG_IDL ${CMAKE_CURRENT_SOURCE_DIR}/opinion_game.idl)
set(OG_IDL_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(OG_IDL_OUT
  ${OG_IDL_GEN}/opinion_game.h ${OG_IDL_GEN}/opinion_game.cxx
  ${OG_IDL_GEN}/opinion_gamePubSubTypes.h ${OG_IDL_GEN}/opinion_gamePubSubTypes.cxx)
add_custom_command(
  OUTPUT ${OG_IDL_OUT}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${OG_IDL_GEN}
  COMMAND ${FASTDDSGEN} -replace -d ${OG_IDL_GEN} ${OG_IDL}
  DEPENDS ${OG_IDL}
  COMMENT "fastddsgen opinion_game.idl"
  VERBATIM)

add_library(og_idl ${OG_IDL_OUT})
# only the two headers, included as "opinion_game.h" and
# "opinion_gamePubSubTypes.h" (the top-level CMakeLists.txt)
og_headers(og_idl PUBLIC SYSTEM BASE ${OG_IDL_GEN} opinion_game.h opinion_gamePubSubTypes.h)
target_link_libraries(og_idl PUBLIC fastrtps fastcdr)
# generated code: not ours to warn about
target_compile_options(og_idl PRIVATE -w)
