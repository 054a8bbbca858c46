"""Protocol-faithful controller simulator (imports ``protocol`` only)."""
