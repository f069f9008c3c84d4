"""Limit-cycle continuation (thesis section 5.1, figures 5.2-5.4, Table 5.2)."""
