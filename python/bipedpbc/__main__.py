from bipedpbc_command import main

main()
