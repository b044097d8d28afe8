import sys

from sphfv.core.cli import main

sys.exit(main())
