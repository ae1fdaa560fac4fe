"""Data files the product ships (flight logs; README.md here cites their source), read via resources."""
