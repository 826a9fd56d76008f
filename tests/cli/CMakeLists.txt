# End-to-end checks of the `tilecast` command: exit codes, messages, files written.
set(cases help render-default render-modes render-errors render-progressive phantom-info-convert load-errors raw-input)
foreach(case IN LISTS cases)
  add_test(NAME cli.${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${case} $<TARGET_FILE:tilecast_cli>
            ${CMAKE_CURRENT_BINARY_DIR}/work-${case} ${PROJECT_SOURCE_DIR}/../shared/data)
endforeach()
add_test(NAME readme.commands COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_test.sh ${PROJECT_SOURCE_DIR})
