find_package(SQLite3 REQUIRED)
oakink_add_module(repo SOURCES store.cpp importers.cpp DEPS oakink::oak PRIVATE_DEPS SQLite::SQLite3)
