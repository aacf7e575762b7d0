# idl/ (added with its issue)
