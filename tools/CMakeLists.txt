add_subdirectory(tilecast)
