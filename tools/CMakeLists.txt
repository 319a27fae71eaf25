# cli/: sail_cli, the plumbing the programs' mains share.
add_subdirectory(cli)

# One folder a program, each with its CMakeLists.txt (and its install rule).
add_subdirectory(sail-can)
add_subdirectory(sail-firmware)
add_subdirectory(sail-bench)
if(SAIL_HOST_PARTS)
  add_subdirectory(sail-plant)
  add_subdirectory(sail-vsl)
  add_subdirectory(sail-calibrate)
endif()
