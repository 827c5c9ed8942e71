# Warnings (as errors) and sanitizers for Pelton's own targets only: third-party headers
# come in as SYSTEM includes through their imported targets and are not affected.
function(pelton_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Woverloaded-virtual)
  if(PELTON_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  # GCC 12 reports false -Wrestrict/-Warray-bounds/-Wstringop-overflow positives inside
  # libstdc++'s std::string at -O2 (GCC bugs 105329, 105651): not our code's problem.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict -Wno-array-bounds -Wno-stringop-overflow)
  endif()
  # With -fsanitize=address GCC's flow analysis reports maybe-uninitialized inside
  # libstdc++ (std::function in std::regex); the Release build keeps the warning.
  if(PELTON_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()

if(PELTON_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
