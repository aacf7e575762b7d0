# tests for ipc/ (added with that issue)
