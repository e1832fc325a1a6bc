# The catkin workspace of the ActiveShuttle DevKit stack: the top-level CMake
# file of its source space src/, where catkin_make looks for it. `make build`
# configures it into build/ and devel/; a ROS user's plain `catkin_make` (and
# `catkin_make install`) in the repository root does the same
# (README.md, "Quick start").
cmake_minimum_required(VERSION 3.14)
project(activeshuttle_devkit_ws)

# The workspace's venv (made by `make setup`) is the Python of the build
# unless one is given: only it has fmpy, which add_fmu() takes the FMI headers
# from, and the node scripts must run it.
get_filename_component(_ws_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
if(NOT PYTHON_EXECUTABLE)
  if(NOT EXISTS "${_ws_root}/.venv/bin/python")
    # Else catkin would take the first python3 on PATH, and fail later and obscurely.
    message(FATAL_ERROR "${_ws_root}/.venv/bin/python is missing: run 'make setup' in "
      "${_ws_root} first (it makes the venv), or name a Python with -DPYTHON_EXECUTABLE=")
  endif()
  set(PYTHON_EXECUTABLE "${_ws_root}/.venv/bin/python" CACHE FILEPATH "the workspace's venv")
endif()

find_package(catkin REQUIRED)
catkin_workspace()

# The install space's node scripts. catkin_install_python keeps their
# `#!/usr/bin/env python3`, which finds Debian's Python, without the venv's
# fmpy, unless the venv is activated. The devel space's relays name
# PYTHON_EXECUTABLE itself; give the installed scripts of this workspace's
# packages the same, so that `source install/setup.bash; rosrun ...` works as
# `source devel/setup.bash; rosrun ...` does. (This runs after the packages'
# own install rules: from CMake 3.14 on, subdirectories install in the order
# they were added.)
file(GLOB _manifests "${CMAKE_CURRENT_LIST_DIR}/*/package.xml")
set(_packages "")
foreach(manifest ${_manifests})
  file(READ "${manifest}" _xml)
  string(REGEX MATCH "<name>[ \t\n]*([A-Za-z0-9_]+)" _ "${_xml}")
  list(APPEND _packages "${CMAKE_MATCH_1}")
endforeach()
install(CODE "
  foreach(pkg ${_packages})
    file(GLOB scripts \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/\${pkg}/*\")
    foreach(script \${scripts})
      if(NOT IS_DIRECTORY \"\${script}\")
        file(READ \"\${script}\" head LIMIT 64)
        if(head MATCHES \"^#![ \\t]*/usr/bin/env[ \\t]+python3?[ \\t]*\\n\")
          file(READ \"\${script}\" text)
          string(REGEX REPLACE \"^#![^\\n]*\" \"#!${PYTHON_EXECUTABLE}\" text \"\${text}\")
          file(WRITE \"\${script}\" \"\${text}\")
          message(STATUS \"Python: \${script} runs ${PYTHON_EXECUTABLE}\")
        endif()
      endif()
    endforeach()
  endforeach()
")
