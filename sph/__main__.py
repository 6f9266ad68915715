import sys

from sph.cli import main

sys.exit(main())
