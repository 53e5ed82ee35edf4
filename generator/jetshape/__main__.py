"""`python -m jetshape ...` is the `jetshape` command."""
import sys

from .cli import main

sys.exit(main())
