# expect: storage must be one of 'mcap', 'sqlite3' (got 'bagfile')
/**:
  ros__parameters:
    storage: "bagfile"
