"""The jetshape C runtime, its CMake package and board support (package data; see jetshape.util.resources)."""
