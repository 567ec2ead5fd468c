# zlib inflates deflated ZIP members (.npz archives, torch.save files; zip.cpp), privately.
find_package(ZLIB REQUIRED)
oakink_add_module(core SOURCES errors.cpp files.cpp md5.cpp progress.cpp zip.cpp npy.cpp DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS ZLIB::ZLIB
  PACKAGES "Eigen3 3.3 NO_MODULE" "Threads" "ZLIB")
target_include_directories(oakink_core PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
# A sanitizer build's installed libraries call the sanitizer runtime, so whatever links them
# must link it too, and must be compiled with the same sanitizers: Eigen, for one, allocates
# differently under ASan (__SANITIZE_ADDRESS__), and a matrix the library allocated was freed
# by an uninstrumented user's inline code with the wrong call. (The package test of
# scripts/sanitize.sh found both.) Every module depends on core, so its options reach them all.
if(OAKINK_SANITIZE AND NOT OAKINK_FUZZ)
  target_compile_options(oakink_core INTERFACE $<INSTALL_INTERFACE:-fsanitize=${OAKINK_SANITIZE}>)
  target_link_options(oakink_core INTERFACE $<INSTALL_INTERFACE:-fsanitize=${OAKINK_SANITIZE}>)
endif()
