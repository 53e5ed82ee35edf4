"""The Jinja2 templates of the generated C (package data; see jetshape.util.resources)."""
