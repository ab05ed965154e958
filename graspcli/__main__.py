"""``python -m graspcli``."""

from graspcli.cli import main

if __name__ == "__main__":
    main()
