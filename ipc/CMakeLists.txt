# ipc/ (added with its issue)
