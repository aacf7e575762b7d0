# daemon/ (added with its issue)
