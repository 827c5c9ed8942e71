# The docs are part of the product: the plugin guide's code compiles and works as shown,
# and no file refers to a document the repository does not have.
find_program(PELTON_BASH bash REQUIRED)
add_test(NAME PluginGuide.EveryCodeBlockBuildsAPluginThatPassesSelftest
         COMMAND "${PELTON_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/plugin_guide_blocks.sh"
                 "${CMAKE_BINARY_DIR}" "${CMAKE_SOURCE_DIR}/docs/plugin-guide.md")
# Installs this build into a temporary prefix and builds a plugin against it: minutes under
# the sanitizers, and the sanitized core would need the plugin sanitized too.
set_tests_properties(PluginGuide.EveryCodeBlockBuildsAPluginThatPassesSelftest PROPERTIES
                     LABELS "slow;docs" ENVIRONMENT "PELTON_PLUGIN_PATH=" TIMEOUT 900)

find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${CMAKE_SOURCE_DIR}/.git")
  add_test(NAME Docs.NoReferenceToADocumentOutsideTheRepository
           COMMAND "${PELTON_BASH}" "${CMAKE_SOURCE_DIR}/.ci/check-doc-refs"
           WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}")
  set_tests_properties(Docs.NoReferenceToADocumentOutsideTheRepository PROPERTIES LABELS "docs")
endif()
