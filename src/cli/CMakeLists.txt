# The `oakink` program: main.cpp plus one cmd_<area>.cpp per command group; each group
# registers itself with the registry in commands.hpp, so adding a group touches no other file.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(oakink ${CLI_SOURCES})
target_link_libraries(oakink PRIVATE oakink_all CLI11::CLI11 nlohmann_json::nlohmann_json oakink_warnings)
set_target_properties(oakink PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# `oakink serve` serves the web app assembled beside the program (build/web).
if(TARGET oakink_web)
  add_dependencies(oakink oakink_web)
endif()
