# The loaders' fuzz harnesses (docs/reliability.md). With SINEW_FUZZ (Clang): libFuzzer executables
# under AddressSanitizer and UndefinedBehaviorSanitizer, each run for SINEW_FUZZ_SECONDS as a test
# from a copy of its seed corpus. Otherwise: each harness is linked to a replay driver and runs
# over its committed seeds, so that the harnesses build and the seeds pass with any compiler.
set(SINEW_FUZZ_HARNESSES manifest pgm nrrd_raw stack)
if(SINEW_WITH_PNG AND TARGET PNG::PNG)
  list(APPEND SINEW_FUZZ_HARNESSES png)
endif()
if(SINEW_WITH_ZLIB AND TARGET ZLIB::ZLIB)
  list(APPEND SINEW_FUZZ_HARNESSES nrrd_gzip nifti)
endif()
set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

if(SINEW_FUZZ)
  set(SINEW_FUZZ_SECONDS 30 CACHE STRING "How long each fuzz test runs [s]")
  foreach(h IN LISTS SINEW_FUZZ_HARNESSES)
    add_executable(fuzz_${h} fuzz_${h}.cpp)
    target_link_libraries(fuzz_${h} PRIVATE sinew::sinew)
    target_compile_options(fuzz_${h} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer,address,undefined)
    # a working corpus beside the committed seeds, which the run only reads
    set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus_${h})
    add_test(NAME "fuzz: ${h} for ${SINEW_FUZZ_SECONDS} s"
      COMMAND sh -c "rm -rf '${work}' && mkdir -p '${work}' && \
        exec '$<TARGET_FILE:fuzz_${h}>' -max_total_time=${SINEW_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 \
          -max_len=65536 -print_final_stats=1 '${work}' '${corpus}/${h}'")
  endforeach()
else()
  foreach(h IN LISTS SINEW_FUZZ_HARNESSES)
    add_executable(fuzz_replay_${h} fuzz_${h}.cpp replay.cpp)
    target_link_libraries(fuzz_replay_${h} PRIVATE sinew::sinew sinew_warnings)
    add_test(NAME "fuzz seeds: the ${h} harness passes its seed corpus" COMMAND fuzz_replay_${h} ${corpus}/${h})
  endforeach()
  if(SINEW_WITH_ZLIB AND TARGET ZLIB::ZLIB)
    add_executable(fuzz_make_seeds make_seeds.cpp)
    target_link_libraries(fuzz_make_seeds PRIVATE sinew::sinew sinew_warnings)
  endif()
endif()
