# End-to-end checks of the `tilecast` command: exit codes, messages, files written.
set(cases help params keygen-serve render-default render-modes render-errors render-dose render-surfaces render-clip render-progressive render-repeat diff-reference phantom-info-convert load-errors raw-input info-json dvh render-annotate-session demo-headless)
foreach(case IN LISTS cases)
  add_test(NAME cli.${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${case} $<TARGET_FILE:tilecast_cli>
            ${CMAKE_CURRENT_BINARY_DIR}/work-${case} ${PROJECT_SOURCE_DIR}/../shared/data)
endforeach()
add_test(NAME readme.commands COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_test.sh ${PROJECT_SOURCE_DIR}
         $<TARGET_FILE:tilecast_cli> ${CMAKE_CURRENT_BINARY_DIR}/work-readme)

# The Python client, written from docs/PROTOCOL.md alone, against a real server. Debian's python3
# (with python3-zmq from tools/install-deps.sh), not whichever python3 comes first on PATH.
find_program(TILECAST_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(TILECAST_DEBIAN_PYTHON)
  add_test(NAME python.client
    COMMAND ${TILECAST_DEBIAN_PYTHON} ${PROJECT_SOURCE_DIR}/tests/transport/test_python_client.py
            $<TARGET_FILE:tilecast_cli>)
  set_tests_properties(python.client PROPERTIES TIMEOUT 120)
endif()

# A camera change through a namespace whose loopback the kernel shapes to 100 KB/s (needs root;
# skipped with a message without it).
add_test(NAME link.shaped_namespace
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shaped_link_test.sh $<TARGET_FILE:tilecast_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/work-shaped-link)
set_tests_properties(link.shaped_namespace PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
tilecast_sanitizer_environment()
