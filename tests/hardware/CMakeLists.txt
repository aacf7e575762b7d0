# tests for hardware/ (added with that issue)
