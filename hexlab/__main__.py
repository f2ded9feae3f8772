import sys

from hexlab.cli import main

sys.exit(main())
