import sys

from dynfx.cli import main

sys.exit(main())
