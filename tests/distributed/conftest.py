import sys
from pathlib import Path

# The distributed tests share helpers.py beside them (tests/ has no packages).
sys.path.insert(0, str(Path(__file__).parent))
