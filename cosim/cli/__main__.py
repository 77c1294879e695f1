"""``python -m cosim.cli`` is ``nfad``."""
import sys

from .main import main

sys.exit(main())
