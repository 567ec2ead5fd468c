# zlib inflates deflated ZIP members (.npz archives, torch.save files; zip.cpp), privately.
find_package(ZLIB REQUIRED)
oakink_add_module(core SOURCES errors.cpp files.cpp md5.cpp progress.cpp zip.cpp npy.cpp DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS ZLIB::ZLIB
  PACKAGES "Eigen3 3.3 NO_MODULE" "Threads" "ZLIB")
target_include_directories(oakink_core PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
# A sanitizer build's installed libraries call the sanitizer runtime, so whatever links them
# must link it too (the package test of scripts/sanitize.sh found the installed libraries
# unusable without it). Every module depends on core, so its link option reaches them all.
if(OAKINK_SANITIZE AND NOT OAKINK_FUZZ)
  target_link_options(oakink_core INTERFACE $<INSTALL_INTERFACE:-fsanitize=${OAKINK_SANITIZE}>)
endif()
