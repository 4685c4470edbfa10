"""Planning: scenarios (§2), path geometry (§3–4) and the pymoo Problem."""
