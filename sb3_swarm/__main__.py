import sys

from sb3_swarm.cli import main

sys.exit(main())
