# The viewer's server (`oakink serve`): a JSON / binary API over a repository, the web app's
# files and the review's writes. cpp-httplib (Debian libcpp-httplib-dev, through pkg-config)
# is private to it. The web app beside it (web/) is assembled into the build folder's web/
# (its modules plus three.js from web/node_modules, installed by scripts/setup.sh with npm ci).
# Not part of the installed C++ package (docs/cpp-package.md): it is the program's server.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
file(GLOB serve_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(serve INTERNAL
  SOURCES ${serve_sources}
  DEPS oakink::repo oakink::ink oakink::tink oakink::learn oakink::render oakink::hand oakink::geom nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::HTTPLIB)

# The web app: the files of web/app and web/index.html, and three.js's module build and the
# orbit controls, copied to <build>/web (served from there; `--web DIR` serves another copy).
set(web_src ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(web_out ${PROJECT_BINARY_DIR}/web)
file(GLOB_RECURSE web_app_files CONFIGURE_DEPENDS ${web_src}/app/* ${web_src}/index.html)
set(three ${web_src}/node_modules/three)
set(web_outputs "")
set(web_commands "")
foreach(f ${web_app_files})
  file(RELATIVE_PATH rel ${web_src} ${f})
  list(APPEND web_outputs ${web_out}/${rel})
  list(APPEND web_commands COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${web_out}/${rel})
endforeach()
if(EXISTS ${three}/build/three.module.js)
  foreach(rel build/three.module.js build/three.core.js examples/jsm/controls/OrbitControls.js)
    if(EXISTS ${three}/${rel})
      get_filename_component(name ${rel} NAME)
      list(APPEND web_outputs ${web_out}/vendor/${name})
      list(APPEND web_commands COMMAND ${CMAKE_COMMAND} -E copy_if_different ${three}/${rel} ${web_out}/vendor/${name})
    endif()
  endforeach()
  set(OAKINK_WEB_THREE ON PARENT_SCOPE)
else()
  message(WARNING "three.js is not installed (${three}): run scripts/setup.sh (npm ci in ${web_src}); "
                  "`oakink serve` will answer the API but the web app cannot draw")
  set(OAKINK_WEB_THREE OFF PARENT_SCOPE)
endif()
add_custom_command(OUTPUT ${web_outputs}
  ${web_commands}
  DEPENDS ${web_app_files}
  COMMENT "Assembling the web app in ${web_out}")
add_custom_target(oakink_web ALL DEPENDS ${web_outputs})
