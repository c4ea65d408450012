import sys

from trunkrs.cli import main

sys.exit(main())
