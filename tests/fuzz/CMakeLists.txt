# Fuzz targets (libFuzzer's LLVMFuzzerTestOneInput) for everything that parses what a peer or a
# user sends: tile messages, control requests, transfer functions, volume files. The default
# build replays each seed corpus through its target as a test; -DTILECAST_FUZZ=ON (clang) also
# builds the fuzzers themselves (tools/fuzz.sh builds and runs one under ASan and UBSan).
set(fuzz_targets packet control transfer_function volume_loaders)
foreach(target IN LISTS fuzz_targets)
  add_executable(tilecast_replay_${target} replay_main.cpp fuzz_${target}.cpp)
  target_link_libraries(tilecast_replay_${target} PRIVATE tilecast::engine tilecast::transport tilecast_flags)
  add_test(NAME fuzz.replay.${target}
           COMMAND tilecast_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  if(TILECAST_FUZZ)
    add_executable(tilecast_fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(tilecast_fuzz_${target} PRIVATE tilecast::engine tilecast::transport tilecast_flags)
    target_link_options(tilecast_fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
tilecast_sanitizer_environment()
