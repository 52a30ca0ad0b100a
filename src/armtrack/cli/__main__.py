import sys

from armtrack.cli import main

sys.exit(main())
