"""The experiments of the paper's Section 7, by the names ``wmm-assist run NAME`` uses."""
