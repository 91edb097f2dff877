# Documentation checks. Docs.ReadmeSnippets compiles and links every ```cpp block of
# README.md against this build's installed package (see readme_snippets.cpp for the
# marker comments, README.md "Code snippets in this README" for the convention). The
# blocks are read when the test runs, so editing README.md needs no reconfigure.
set(_san_flags "")
if(SIMHUMAN_SANITIZE)
  set(_san_flags "-fsanitize=address,undefined -fno-omit-frame-pointer")
elseif(SIMHUMAN_TSAN)
  set(_san_flags "-fsanitize=thread -fno-omit-frame-pointer")
endif()
add_executable(readme_snippets readme_snippets.cpp)
simhuman_warnings(readme_snippets)
add_test(NAME Docs.ReadmeSnippets
  COMMAND ${CMAKE_COMMAND}
    -DTOOL=$<TARGET_FILE:readme_snippets>
    -DREADME=${PROJECT_SOURCE_DIR}/README.md
    -DSIMHUMAN_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/readme-work
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DBUILD_TYPE=$<CONFIG>
    -DEXTRA_FLAGS=${_san_flags}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_readme_snippets.cmake)
set_tests_properties(Docs.ReadmeSnippets PROPERTIES TIMEOUT 600 LABELS docs)
