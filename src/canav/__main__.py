import sys

from canav.cli import main

sys.exit(main())
