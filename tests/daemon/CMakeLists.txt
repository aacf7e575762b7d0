# tests for daemon/ (added with that issue)
