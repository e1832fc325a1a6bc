# The catkin workspace of the ActiveShuttle DevKit stack.
#
# The repository root is the workspace source space: catkin_workspace() finds
# every package under src/. Build it with `make build` (build/ and devel/), or
# as a ROS user would, from the repository root:
#   catkin_make --source . -DPYTHON_EXECUTABLE=$PWD/.venv/bin/python [install]
# (README.md, "Building with catkin_make").
cmake_minimum_required(VERSION 3.14)
project(activeshuttle_devkit_ws)

# catkin looks for packages in every folder below the source space, and an
# install space holds a package.xml for each package it installed: the second
# catkin_make would find each package twice. Folders holding a CATKIN_IGNORE
# are skipped, so give one to each build, devel and install folder (and the
# venv) that lies inside the source space, before catkin looks.
function(_ignore_for_catkin dir create)
  file(RELATIVE_PATH rel "${CMAKE_SOURCE_DIR}" "${dir}")
  if(NOT rel OR rel MATCHES "^\\.\\./")
    return()  # the source space itself, or outside it
  endif()
  if(create)
    file(MAKE_DIRECTORY "${dir}")
  endif()
  if(IS_DIRECTORY "${dir}")
    file(TOUCH "${dir}/CATKIN_IGNORE")
  endif()
endfunction()
# This configuration's own folders (created now if need be), then the usual
# ones of other configurations, where they exist.
foreach(dir "${CMAKE_BINARY_DIR}" "${CATKIN_DEVEL_PREFIX}" "${CMAKE_INSTALL_PREFIX}")
  if(dir)
    _ignore_for_catkin("${dir}" TRUE)
  endif()
endforeach()
foreach(dir build devel install build_isolated devel_isolated install_isolated .venv)
  _ignore_for_catkin("${CMAKE_SOURCE_DIR}/${dir}" FALSE)
endforeach()

find_package(catkin REQUIRED)
catkin_workspace()

# The install space's node scripts. catkin_install_python keeps their
# `#!/usr/bin/env python3`, which finds Debian's Python, without the venv's
# fmpy, unless the venv is activated. The devel space's relays name
# PYTHON_EXECUTABLE itself; give the installed scripts of this workspace's
# packages the same, so that `source install/setup.bash; rosrun ...` works as
# `source devel/setup.bash; rosrun ...` does. (Runs after the packages' own
# install rules: CMake 3.14 installs subdirectories in declaration order.)
file(GLOB _manifests "${CMAKE_SOURCE_DIR}/src/*/package.xml")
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
