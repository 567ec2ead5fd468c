oakink_add_module(core SOURCES errors.cpp files.cpp md5.cpp progress.cpp DEPS Eigen3::Eigen Threads::Threads)
target_include_directories(oakink_core PUBLIC ${PROJECT_BINARY_DIR}/generated)
