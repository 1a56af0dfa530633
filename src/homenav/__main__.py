import sys

from homenav.cli import main

sys.exit(main())
